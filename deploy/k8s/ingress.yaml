# The API from outside the cluster through ingress-nginx (kubernetes/ingress-nginx),
# with the settings deploy/nginx/verbd.conf gives Debian's nginx: bodies up to
# verbd's --max-body-bytes (16 MiB), event streams unbuffered and long-lived,
# and one client address to one replica (live-recognition streams are per
# replica). ingress-nginx sends requests to the pods directly (not through the
# Service's address), so the Service's sessionAffinity does not apply here:
# upstream-hash-by does. Two Ingresses, because buffering is set per Ingress:
# the event-stream routes (unbuffered) and everything else (buffered, so a
# slow reader holds nginx's memory, not a verbd thread).
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  # Every route but the event streams.
  name: verbd-api
  labels:
    # Grouped with the other objects of verbd.
    app.kubernetes.io/name: verbd
    app.kubernetes.io/component: api
  annotations:
    # One client address, one replica.
    nginx.ingress.kubernetes.io/upstream-hash-by: "$binary_remote_addr"
    # verbd's --max-body-bytes.
    nginx.ingress.kubernetes.io/proxy-body-size: "16m"
    # Whole request bodies read before verbd is contacted; responses buffered.
    nginx.ingress.kubernetes.io/proxy-request-buffering: "on"
    nginx.ingress.kubernetes.io/proxy-buffering: "on"
    # The slowest bounded work (classify, recognize, ?wait= training) answers within this.
    nginx.ingress.kubernetes.io/proxy-read-timeout: "300"
spec:
  # The ingress-nginx controller's class.
  ingressClassName: nginx
  rules:
    - # Your host name: replace this placeholder (TLS: add spec.tls with a certificate Secret).
      host: verbd.example.com
      http:
        paths:
          - # Every path.
            path: /
            pathType: Prefix
            backend:
              service:
                name: verbd-api
                port:
                  name: http
---
# The Server-Sent-Events routes of live recognition, executions and model
# training: passed on as they come, open up to an hour.
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  # The event streams.
  name: verbd-api-events
  labels:
    # Grouped with the other objects of verbd.
    app.kubernetes.io/name: verbd
    app.kubernetes.io/component: api
  annotations:
    # As verbd-api: a stream's events come from the replica holding it.
    nginx.ingress.kubernetes.io/upstream-hash-by: "$binary_remote_addr"
    # The paths below are regular expressions (the same as verbd.conf's location).
    nginx.ingress.kubernetes.io/use-regex: "true"
    # Events pass on as they come.
    nginx.ingress.kubernetes.io/proxy-buffering: "off"
    # An event stream stays open while events flow.
    nginx.ingress.kubernetes.io/proxy-read-timeout: "3600"
spec:
  # As verbd-api.
  ingressClassName: nginx
  rules:
    - # As verbd-api.
      host: verbd.example.com
      http:
        paths:
          - # GET /v1/streams/{id}/events, /v1/executions/{id}/events, /v1/verbs/{verb}/model/events.
            path: /v1/((streams|executions)/[^/]+|verbs/[^/]+/model)/events$
            pathType: ImplementationSpecific
            backend:
              service:
                name: verbd-api
                port:
                  name: http
