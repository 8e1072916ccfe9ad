# One study behind a TLS reverse proxy (README, "Running behind a reverse proxy"). The study
# folder holds protocol.json (its paths relative to it), the features CSV and the videos.
#   SCALESTUDY_ADMIN_TOKEN=... docker compose -f docker/compose.yaml up -d
services:
  scalestudy:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: scalestudy:latest
    restart: unless-stopped
    environment:
      SCALESTUDY_ADMIN_TOKEN: ${SCALESTUDY_ADMIN_TOKEN:?set an admin token of at least 16 characters}
    volumes:
      - scalestudy-data:/data
      - ./study:/study:ro
    ports:
      # Only on the host's loopback: the reverse proxy terminates TLS and forwards here.
      - "127.0.0.1:8080:8080"
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/healthz"]
      interval: 30s
      timeout: 3s
      retries: 3
      start_period: 20s
volumes:
  scalestudy-data:
