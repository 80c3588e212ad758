# Workers: `verbd worker` processes on the shared PostgreSQL database, which
# claim execution and training jobs (a lease each: a job of a worker that
# died is claimed again when its lease expires). No HTTP API; each serves
# /livez, /readyz and /metrics on its operations port. Scale with
# `kubectl scale deployment verbd-worker --replicas=N`.
apiVersion: apps/v1
kind: Deployment
metadata:
  # The workers' Deployment.
  name: verbd-worker
  labels:
    # Grouped with the other objects of verbd.
    app.kubernetes.io/name: verbd
    app.kubernetes.io/component: worker
spec:
  # Two workers; each runs --workers jobs at once.
  replicas: 2
  # The pods this Deployment owns (the template's labels).
  selector:
    matchLabels:
      app.kubernetes.io/name: verbd
      app.kubernetes.io/component: worker
  template:
    metadata:
      # Matched by the selector above and by the Service below.
      labels:
        app.kubernetes.io/name: verbd
        app.kubernetes.io/component: worker
    spec:
      # SIGTERM interrupts the job in progress (it goes back to the queue for
      # another worker); killed after this.
      terminationGracePeriodSeconds: 30
      # The image's user (deploy/Dockerfile: uid 10001), never root.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      containers:
        - # The one container of the pod.
          name: verbd
          # The same image as api.yaml's.
          image: verbd:latest
          # As api.yaml.
          imagePullPolicy: IfNotPresent
          # --listen: the operations port on all interfaces of the pod (the
          #   `ops` port below), for the probes and a metrics scraper.
          # --workers 1: simulator threads, one job each; planning is
          #   CPU-bound, so one per core of the CPU limit below.
          # --db is VERBD_DB below, from the Secret.
          args: ["worker", "--listen", "0.0.0.0:8081", "--workers", "1"]
          env:
            # --db: the database URL (secret.yaml.example, key database-url).
            - name: VERBD_DB
              valueFrom:
                secretKeyRef:
                  name: verbd
                  key: database-url
            # As api.yaml.
            - name: VERBD_LOG_LEVEL
              value: info
          ports:
            - # /livez, /readyz and /metrics (no API).
              name: ops
              containerPort: 8081
              protocol: TCP
          # Restart the container when the process stops answering.
          livenessProbe:
            httpGet:
              path: /livez
              port: ops
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          # Ready: the database reachable and its schema this code's.
          readinessProbe:
            httpGet:
              path: /readyz
              port: ops
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 2
          # One simulator thread and the trainer: a core each at most. Memory:
          # a planning job's world and search, and the trainer's
          # --max-trainer-memory-mb (256 MiB) of warm state.
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 1Gi
          # No privilege beyond the user's.
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
---
# The workers' operations ports, for a metrics scraper that discovers pods by
# Service (e.g. a Prometheus ServiceMonitor on port `ops`). Headless: no
# virtual address, one DNS record per worker pod.
apiVersion: v1
kind: Service
metadata:
  # verbd-worker-ops.<namespace>.svc resolves to every worker pod.
  name: verbd-worker-ops
  labels:
    # Grouped with the other objects of verbd.
    app.kubernetes.io/name: verbd
    app.kubernetes.io/component: worker
spec:
  # Headless.
  clusterIP: None
  # The worker pods of the Deployment above.
  selector:
    app.kubernetes.io/name: verbd
    app.kubernetes.io/component: worker
  ports:
    - # The pods' `ops` port.
      name: ops
      port: 8081
      targetPort: ops
      protocol: TCP
