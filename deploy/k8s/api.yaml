# The HTTP API: `verbd serve` replicas on the shared PostgreSQL database, no
# execution jobs in-process (--workers 0: worker.yaml runs them). Any replica
# answers any request except a live-recognition stream's: a stream
# (POST /v1/streams, its states and events) lives in the memory of the replica
# that created it, so a client keeps its stream on one replica (the Service's
# sessionAffinity below, the Ingress's upstream-hash-by in ingress.yaml).
apiVersion: apps/v1
kind: Deployment
metadata:
  # The API's Deployment.
  name: verbd-api
  labels:
    # Grouped with the other objects of verbd.
    app.kubernetes.io/name: verbd
    app.kubernetes.io/component: api
spec:
  # Two replicas: one may restart while the other serves.
  replicas: 2
  # The pods this Deployment owns (the template's labels).
  selector:
    matchLabels:
      app.kubernetes.io/name: verbd
      app.kubernetes.io/component: api
  # One replica at a time, never fewer than one ready.
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      # Matched by the selector above and by the Service below.
      labels:
        app.kubernetes.io/name: verbd
        app.kubernetes.io/component: api
    spec:
      # SIGTERM, then --drain-seconds with /readyz failing (the endpoints
      # drop the pod), then in-flight requests finish; killed after this.
      terminationGracePeriodSeconds: 30
      # The image's user (deploy/Dockerfile: uid 10001), never root.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      containers:
        - # The one container of the pod.
          name: verbd
          # deploy/Dockerfile's image (docker build -t verbd): push it to your
          # registry and name it here, e.g. registry.example.com/verbd:0.1.0.
          image: verbd:latest
          # Pull when the tag is not on the node (set Always for a moving tag).
          imagePullPolicy: IfNotPresent
          # --listen: all interfaces of the pod, port 8080 (the `http` port
          #   below), allowed beyond loopback because VERBD_API_KEYS is set.
          # --workers 0: no simulator threads in the API pods.
          # --drain-seconds 5: after SIGTERM, /readyz fails 5 s before the
          #   listener closes, so that traffic moves away first.
          # --db is VERBD_DB below, from the Secret.
          args: ["serve", "--listen", "0.0.0.0:8080", "--workers", "0", "--drain-seconds", "5"]
          env:
            # --db: the database URL (secret.yaml.example, key database-url).
            - name: VERBD_DB
              valueFrom:
                secretKeyRef:
                  name: verbd
                  key: database-url
            # --api-keys: the key file mounted below.
            - name: VERBD_API_KEYS
              value: /run/verbd-keys/api-keys
            # The image allows serving without keys; here a missing key file
            # must stop the pod instead (fail closed).
            - name: VERBD_ALLOW_UNAUTHENTICATED
              value: "false"
            # One JSON object per line on stdout, for the cluster's log collector.
            - name: VERBD_LOG_LEVEL
              value: info
          ports:
            - # The API, /livez, /readyz and /metrics (scrape it here).
              name: http
              containerPort: 8080
              protocol: TCP
          # Restart the container when the process stops answering.
          livenessProbe:
            httpGet:
              path: /livez
              port: http
            # Give the start (migrations, model caches) time first.
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          # In the Service's endpoints only while ready: the database
          # reachable, its schema this code's, not draining.
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          # Requests: what the scheduler reserves. Limits: memory above
          # --memory-budget (1 GiB of in-flight requests) plus
          # --max-trainer-memory-mb (256 MiB) plus the model caches; CPU for
          # classify/recognize and the trainer.
          resources:
            requests:
              cpu: 500m
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 2Gi
          # The key file, read-only, from the Secret.
          volumeMounts:
            - name: api-keys
              mountPath: /run/verbd-keys
              readOnly: true
          # No privilege beyond the user's.
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
      volumes:
        # Only the Secret's api-keys entry, as the file `api-keys`; mode 0444:
        # the file belongs to root and the container runs as uid 10001.
        - name: api-keys
          secret:
            secretName: verbd
            items:
              - key: api-keys
                path: api-keys
            defaultMode: 0444
---
# The replicas behind one virtual address, for the Ingress (ingress.yaml) and
# for clients inside the cluster (http://verbd-api).
apiVersion: v1
kind: Service
metadata:
  # The name clients inside the cluster use.
  name: verbd-api
  labels:
    # Grouped with the other objects of verbd.
    app.kubernetes.io/name: verbd
    app.kubernetes.io/component: api
spec:
  # A cluster-internal address; the Ingress exposes it outside.
  type: ClusterIP
  # The API pods of the Deployment above.
  selector:
    app.kubernetes.io/name: verbd
    app.kubernetes.io/component: api
  # A client address keeps reaching the same replica (its live-recognition
  # streams are there) through the Service's address, for 3 h of silence.
  sessionAffinity: ClientIP
  sessionAffinityConfig:
    clientIP:
      timeoutSeconds: 10800
  ports:
    - # Port 80 of the Service to the pods' `http` port (8080).
      name: http
      port: 80
      targetPort: http
      protocol: TCP
