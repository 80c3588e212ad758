# docker compose -f deploy/compose.yaml up -d
# The database lives in the named volume `verbd-data`; the API on 127.0.0.1:8080.
services:
  verbd:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: verbd:latest
    command: ["serve", "--listen", "0.0.0.0:8080", "--db", "/data/verbd.db"]
    environment:
      VERBD_LOG_LEVEL: info
      VERBD_HTTP_THREADS: "16"
      # verbd listens on 0.0.0.0 inside the container, which it refuses without keys
      # unless told: the port below is published on loopback only, so serving without
      # keys is allowed. Publish it wider only with a key file (VERBD_API_KEYS).
      VERBD_ALLOW_UNAUTHENTICATED: "true"
      # VERBD_API_KEYS: /run/secrets/verbd-keys   # turn on bearer keys
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - verbd-data:/data
    stop_signal: SIGTERM
    stop_grace_period: 15s
    restart: unless-stopped
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/livez"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 5s

volumes:
  verbd-data:
