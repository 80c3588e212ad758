# verbd scaled out on one machine: PostgreSQL 15, two API replicas behind nginx,
# two worker processes (README "Scaling out").
#   cp deploy/compose.postgres.env.example deploy/compose.postgres.env   # set the password (twice)
#   install -d -m 700 deploy/secrets
#   echo "write teacher $(openssl rand -hex 24)" > deploy/secrets/api-keys  # `read|write NAME SECRET` per line
#   docker compose -f deploy/compose.postgres.yaml up -d --build
# The API is then on http://127.0.0.1:8080 (through nginx) and needs
# `Authorization: Bearer SECRET`. Both files under deploy/ named above are
# git-ignored: they hold secrets.
# tests/deploy/manifests_test.cpp parses this file and checks its flags, ports,
# probe paths, image and names against the code.
# Fields shared by several services below (YAML anchors; `x-` keys are ignored
# by compose).
x-verbd:
  # Every verbd service builds the image from deploy/Dockerfile (once: the
  # others hit the layer cache), never pulls an image of that name.
  build: &verbd-build
    context: ..
    dockerfile: deploy/Dockerfile

services:
  # The shared store: every verbd process of this file reads and writes it.
  postgres:
    # PostgreSQL 15, the major version the tests run against (Debian 12's).
    image: postgres:15
    # POSTGRES_USER, POSTGRES_PASSWORD, POSTGRES_DB: the role and database the
    # image creates on its first start (and VERBD_DB, which it ignores).
    env_file: compose.postgres.env
    volumes:
      # The cluster's files, kept across `docker compose down` (not `down -v`).
      - pg-data:/var/lib/postgresql/data
    # Not published: only the containers of this file reach it, on the
    # compose network, as host `postgres`, port 5432.
    restart: unless-stopped
    healthcheck:
      # Ready once the server accepts connections to verbd's database.
      test: ["CMD-SHELL", "pg_isready -U \"$$POSTGRES_USER\" -d \"$$POSTGRES_DB\" -h 127.0.0.1"]
      interval: 5s
      timeout: 3s
      retries: 10
      # initdb on the first start takes a while before the first check counts.
      start_period: 20s

  # API replica 1: the HTTP API, no execution jobs in-process.
  api-1:
    # Built from deploy/Dockerfile, named as its header says (docker build -t verbd).
    build: *verbd-build
    image: verbd:latest
    # Built here, never pulled (a registry's `verbd` would be someone else's).
    pull_policy: build
    # --listen: all interfaces of the container (nginx reaches it by name);
    #   allowed beyond loopback because VERBD_API_KEYS is set below.
    # --workers 0: no simulator threads here; execution jobs are left to the
    #   `verbd worker` services below.
    # --db is VERBD_DB, its environment twin, from the env file (it holds the password).
    command: ["serve", "--listen", "0.0.0.0:8080", "--workers", "0"]
    # VERBD_DB=postgresql://verbd:PASSWORD@postgres:5432/verbd
    env_file: compose.postgres.env
    environment:
      VERBD_LOG_LEVEL: info
      # The key file mounted from the secret below: /v1 needs a bearer key.
      VERBD_API_KEYS: /run/secrets/api-keys
      # The image allows serving without keys; here a missing key file must
      # stop the replica instead (fail closed).
      VERBD_ALLOW_UNAUTHENTICATED: "false"
      # After SIGTERM, /readyz fails this long before the listener closes.
      VERBD_DRAIN_SECONDS: "2"
    secrets:
      - api-keys
    # Not published: clients come through the proxy.
    depends_on:
      postgres:
        condition: service_healthy
    stop_signal: SIGTERM
    # The drain above plus in-flight requests.
    stop_grace_period: 15s
    restart: unless-stopped
    healthcheck:
      # Healthy = ready for traffic: the store reachable, its schema this
      # code's, not draining (GET /readyz; curl is in the image).
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/readyz"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 10s

  # API replica 2: the same as api-1.
  api-2:
    # As api-1.
    build: *verbd-build
    image: verbd:latest
    pull_policy: build
    # As api-1.
    command: ["serve", "--listen", "0.0.0.0:8080", "--workers", "0"]
    # As api-1.
    env_file: compose.postgres.env
    # As api-1.
    environment:
      VERBD_LOG_LEVEL: info
      VERBD_API_KEYS: /run/secrets/api-keys
      VERBD_ALLOW_UNAUTHENTICATED: "false"
      VERBD_DRAIN_SECONDS: "2"
    # As api-1.
    secrets:
      - api-keys
    # As api-1.
    depends_on:
      postgres:
        condition: service_healthy
    # As api-1.
    stop_signal: SIGTERM
    stop_grace_period: 15s
    restart: unless-stopped
    # As api-1.
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/readyz"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 10s

  # The reverse proxy: deploy/nginx/verbd.conf (its limits, problem+json
  # refusals and unbuffered event streams) with its upstream rewritten to the
  # two replicas.
  proxy:
    # nginx 1.22, the version of Debian 12 that verbd.conf is tested with.
    image: nginx:1.22-alpine
    # The shipped file, read-only; the command below writes the running copy.
    volumes:
      - ./nginx/verbd.conf:/etc/verbd/verbd.conf:ro
    # The upstream line `server 127.0.0.1:8080;` of verbd.conf becomes both
    # replicas. `ip_hash`: a client address always reaches the same replica, as
    # a live-recognition stream needs (POST /v1/streams, its states and its
    # events are held by the replica that created it). nginx resolves the
    # replica names when it starts: after a replica container is recreated
    # (a new address), `docker compose restart proxy`.
    command:
      - sh
      - -c
      - >-
        sed 's/server 127.0.0.1:8080;/ip_hash; server api-1:8080; server api-2:8080;/'
        /etc/verbd/verbd.conf > /etc/nginx/conf.d/default.conf
        && exec nginx -g 'daemon off;'
    ports:
      # verbd.conf listens on 80. Published on loopback only: add TLS (see
      # verbd.conf) before publishing it on other interfaces.
      - "127.0.0.1:8080:80"
    depends_on:
      api-1:
        condition: service_healthy
      api-2:
        condition: service_healthy
    restart: unless-stopped
    healthcheck:
      # Through nginx to a replica (busybox wget is in the alpine image).
      test: ["CMD", "wget", "-q", "-O", "/dev/null", "http://127.0.0.1:80/livez"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 5s

  # Worker 1: runs execution and training jobs claimed from the database; no
  # HTTP API, only its operations port.
  worker-1:
    # As api-1.
    build: *verbd-build
    image: verbd:latest
    pull_policy: build
    # --listen: the ops port (/livez, /readyz, /metrics), on all interfaces of
    #   the container so that a metrics scraper on the compose network reaches it.
    # --workers 1: simulator threads, one job each (planning is CPU-bound:
    #   one per core this container may use).
    # --db is VERBD_DB from the env file, as for the replicas.
    command: ["worker", "--listen", "0.0.0.0:8081", "--workers", "1"]
    # As api-1 (VERBD_DB).
    env_file: compose.postgres.env
    environment:
      VERBD_LOG_LEVEL: info
    # Not published.
    depends_on:
      postgres:
        condition: service_healthy
    # SIGTERM: the job in progress is interrupted and left to another worker.
    stop_signal: SIGTERM
    stop_grace_period: 15s
    restart: unless-stopped
    healthcheck:
      # Ready: the database reachable.
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8081/readyz"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 10s

  # Worker 2: the same as worker-1.
  worker-2:
    # As api-1.
    build: *verbd-build
    image: verbd:latest
    pull_policy: build
    # As worker-1.
    command: ["worker", "--listen", "0.0.0.0:8081", "--workers", "1"]
    # As worker-1.
    env_file: compose.postgres.env
    environment:
      VERBD_LOG_LEVEL: info
    # As worker-1.
    depends_on:
      postgres:
        condition: service_healthy
    # As worker-1.
    stop_signal: SIGTERM
    stop_grace_period: 15s
    restart: unless-stopped
    # As worker-1.
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8081/readyz"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 10s

# The API replicas' key file, mounted at /run/secrets/api-keys.
secrets:
  api-keys:
    file: ./secrets/api-keys

# PostgreSQL's data directory.
volumes:
  pg-data:
