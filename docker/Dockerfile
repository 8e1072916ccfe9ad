# scalestudy server image: built on Debian 12, run as a non-root user with the database on a
# volume. Build from the repository root:
#   docker build -f docker/Dockerfile -t scalestudy .
# Run (the protocol and its features CSV and videos mounted read-only at /study):
#   docker run -p 8080:8080 -v scalestudy-data:/data -v "$PWD/study:/study:ro" \
#     -e SCALESTUDY_ADMIN_TOKEN=... scalestudy
# The build stage's commands are docker/build-steps.sh, which CI runs as it is.

FROM debian:12 AS build
RUN apt-get update \
 && apt-get install -y --no-install-recommends cmake ninja-build g++ pkg-config \
      libeigen3-dev libboost-dev libboost-program-options-dev nlohmann-json3-dev \
      libsqlite3-dev libpq-dev libssl-dev libsodium-dev libcpp-httplib-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt ./
COPY base base
COPY learner learner
COPY environments environments
COPY server server
COPY migrations migrations
COPY web web
COPY study_protocols study_protocols
COPY docker/build-steps.sh docker/build-steps.sh
RUN docker/build-steps.sh /opt/scalestudy /tmp/build

FROM debian:12-slim
# Runtime libraries only (ffmpeg for `scalestudy render`, curl for the health check).
RUN apt-get update \
 && apt-get install -y --no-install-recommends libsqlite3-0 libboost-program-options1.74.0 \
      libcpp-httplib0.11 libpq5 libssl3 libsodium23 ffmpeg curl ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin scalestudy \
 && mkdir -p /data /study /secrets && chown scalestudy:scalestudy /data /secrets
COPY --from=build /opt/scalestudy /opt/scalestudy
USER scalestudy
WORKDIR /data
# The database, its WAL and its server secret (<db>.secret): back up the whole volume.
VOLUME ["/data"]
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s --start-period=20s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["/opt/scalestudy/bin/scalestudy"]
CMD ["serve", "--protocol", "/study/protocol.json", "--db", "/data/study.sqlite3", \
     "--host", "0.0.0.0", "--port", "8080", "--web", "/opt/scalestudy/share/scalestudy/web", \
     "--behind-proxy"]
