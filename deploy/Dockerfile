# verbd: multi-stage image on Debian 12.
#   docker build -f deploy/Dockerfile -t verbd .
#   docker run -p 127.0.0.1:8080:8080 -v verbd-data:/data verbd
#   (with keys: -v ./keys:/run/verbd-keys:ro -e VERBD_API_KEYS=/run/verbd-keys)
# Stage 1 builds with the same dependency script as `make`; stage 2 holds
# only the binary and the run-time libraries, and runs as a non-root user.
FROM debian:12 AS build
WORKDIR /src
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN bash deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DVERBD_TESTS=OFF -DVERBD_BENCH=OFF \
 && cmake --build /build -j"$(nproc)" --target verbd \
 && strip /build/server/verbd

FROM debian:12-slim
# Run-time libraries of the binary (cpp-httplib is a shared library on Debian;
# libpq: the PostgreSQL store, --db postgresql://…; tests/deploy checks the list),
# and Graphviz: `dot` draws the Verb FSMs (GET /v1/verbs/{verb}/model?kind=vfsm&format=svg,
# the machines on the web UI's verb page; without it that route answers 503).
# The web UI itself is embedded in the binary.
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends \
      libcpp-httplib0.11 libsqlite3-0 libpq5 libspdlog1.10 libfmt9 libbox2d2 libyaml-cpp0.7 \
      libssl3 zlib1g libbrotli1 curl ca-certificates graphviz \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin verbd \
 && mkdir -p /data && chown verbd:verbd /data
COPY --from=build /build/server/verbd /usr/local/bin/verbd
USER verbd
VOLUME ["/data"]
EXPOSE 8080
# Inside a container verbd must listen on 0.0.0.0 to be reachable through a
# published port, and verbd refuses a non-loopback --listen without --api-keys.
# The image opts in to serving without keys so that it starts as it is; who can
# reach it is then decided by `-p`: publish on loopback as above, or give a key
# file (VERBD_API_KEYS, which makes this setting moot) before publishing it wider.
ENV VERBD_LISTEN=0.0.0.0:8080 VERBD_DB=/data/verbd.db VERBD_LOG_LEVEL=info VERBD_ALLOW_UNAUTHENTICATED=true
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/livez || exit 1
ENTRYPOINT ["/usr/local/bin/verbd"]
CMD ["serve", "--listen", "0.0.0.0:8080", "--db", "/data/verbd.db"]
