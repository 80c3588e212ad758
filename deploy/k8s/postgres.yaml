# PostgreSQL, the shared store, as an external dependency: a managed database
# or a server outside the cluster, reached inside the cluster by the name
# `verbd-postgres` (the host of database-url in the Secret, secret.yaml).
# verbd needs PostgreSQL 15 or later and a role that owns its database (verbd
# creates and migrates its schema itself at start). To run PostgreSQL in the
# cluster instead, replace this Service by your operator's or a StatefulSet's
# Service of the same name.
apiVersion: v1
kind: Service
metadata:
  # The host name verbd connects to (database-url in the Secret).
  name: verbd-postgres
  labels:
    # Grouped with the other objects of verbd.
    app.kubernetes.io/name: verbd
    app.kubernetes.io/component: database
spec:
  # A DNS alias (CNAME) for a host outside the cluster; no proxying, no ports.
  type: ExternalName
  # Your PostgreSQL server's DNS name: replace this placeholder.
  externalName: postgres.example.internal
