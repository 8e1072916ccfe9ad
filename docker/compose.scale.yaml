# One study on several machines' worth of servers: PostgreSQL, two scalestudy replicas on it, and
# nginx in front (docker/nginx.conf: participants hashed to a replica, media from the shared
# folder). The study folder holds protocol.json (paths relative to it), the features CSV and the
# videos, whose folder is named by the protocol's "videos"; mount it for nginx at
# /srv/media/<study id> (below: the demo's id and folder, change both for yours).
#   POSTGRES_PASSWORD=... SCALESTUDY_ADMIN_TOKEN=... \
#     docker compose -f docker/compose.scale.yaml up -d
# More replicas: copy a replica service and add it to both upstreams of nginx.conf. Replicas
# may be stopped, restarted and upgraded one at a time while the study runs (schema migrations
# are applied by the first that starts, under a lock).
x-replica: &replica
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: scalestudy:latest
  restart: unless-stopped
  environment:
    SCALESTUDY_ADMIN_TOKEN: ${SCALESTUDY_ADMIN_TOKEN:?set an admin token of at least 16 characters}
    # libpq reads the password from here; it is never on a command line.
    PGPASSWORD: ${POSTGRES_PASSWORD:?set the database password}
  command: ["serve", "--protocol", "/study/protocol.json",
            "--db", "postgresql://scalestudy@postgres:5432/scalestudy",
            "--secret-file", "/secrets/link.secret",
            "--host", "0.0.0.0", "--port", "8080", "--web", "/opt/scalestudy/share/scalestudy/web",
            "--behind-proxy", "--registrations-per-minute", "200"]
  volumes:
    - ./study:/study:ro
    # One secret for every replica: the first creates it, the others read it.
    - scalestudy-secrets:/secrets
  depends_on:
    postgres:
      condition: service_healthy
  healthcheck:
    test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/healthz"]
    interval: 30s
    timeout: 3s
    retries: 3
    start_period: 20s

services:
  postgres:
    image: postgres:15
    restart: unless-stopped
    environment:
      POSTGRES_USER: scalestudy
      POSTGRES_DB: scalestudy
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set the database password}
    volumes:
      - scalestudy-postgres:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "scalestudy", "-d", "scalestudy"]
      interval: 5s
      timeout: 3s
      retries: 10

  replica1: *replica
  replica2: *replica

  nginx:
    image: nginx:1.22
    restart: unless-stopped
    command: ["sh", "-c", "mkdir -p /tmp/scalestudy_nginx && exec nginx -g 'daemon off;'"]
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
      - ./study/videos:/srv/media/demo_driver:ro
    ports:
      # Only on the host's loopback: the lab's TLS proxy forwards here.
      - "127.0.0.1:8080:8080"
    depends_on:
      - replica1
      - replica2

volumes:
  scalestudy-postgres:
  scalestudy-secrets:
