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
