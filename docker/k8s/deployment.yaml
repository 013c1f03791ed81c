# embody-server pods: each holds whole rooms (the Ingress hashes ?room= onto them) and is sized
# from the measured per-user cost (docs/performance.md, "A model: users per machine"; the sizing
# is in docs/operations.md, "Many servers"). Apply with the other files of this folder:
#   kubectl apply -f docker/k8s/
apiVersion: apps/v1
kind: Deployment
metadata:
  name: embody-server
  labels:
    app.kubernetes.io/name: embody-server
spec:
  # ceil(users / 200) servers, plus one so that a drained server's rooms have somewhere to go.
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: embody-server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0  # a new server is ready before an old one drains
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: embody-server
      annotations:
        # Prometheus' kubernetes_sd pod role reads these: scrape the metrics port (never the
        # public one: /metrics names rooms and counts).
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: "/metrics"
    spec:
      # SIGTERM drains: 1001 to every session at once, 2 s for the closing handshakes, exit within
      # 5 s (docs/operations.md, "Draining a server"); 15 s is a generous bound.
      terminationGracePeriodSeconds: 15
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001  # the image's embody user (docker/Dockerfile)
        runAsGroup: 10001
      containers:
        - name: embody-server
          image: embody:local  # docker build -f docker/Dockerfile -t embody:local .
          args:
            - --listen=0.0.0.0
            - --port=8080
            # TLS ends at the Ingress; the pod network is not public.
            - --allow-insecure-public
            - --metrics-listen=0.0.0.0:9090
            - --max-connections=300  # 200 planned users per pod plus headroom (4103 beyond)
            # Every client arrives from the ingress controller's few addresses: the per-address cap on
            # connections not yet joined (32 by default) would throttle a room's reconnect after a
            # drain, so it is the total cap here (per-client limits belong to the ingress).
            - --max-pending-per-address=512
            - --web-root=/usr/share/embody/web
            - --mocap-dir=/usr/share/embody/mocap
          env:
            - name: EMBODY_TOKEN_SECRET
              valueFrom:
                secretKeyRef:
                  name: embody-join-tokens
                  key: secret
                  optional: true  # without it the server requires no join tokens
          ports:
            - name: ws
              containerPort: 8080
            - name: metrics
              containerPort: 9090
          # Readiness on /readyz: 200 while the tick runs, 503 once the server is shutting down,
          # so the endpoint leaves the Service before the listener closes.
          readinessProbe:
            httpGet:
              path: /readyz
              port: ws
            periodSeconds: 2
            failureThreshold: 1
          # Liveness on /healthz: the process answers HTTP at all.
          livenessProbe:
            httpGet:
              path: /healthz
              port: ws
            initialDelaySeconds: 5
            periodSeconds: 10
            failureThreshold: 3
          resources:
            # 200 users at ~2.5 millicores each (0.25 % of a core, match gait, 60 Hz poses and
            # frames) is 500m; the tick thread and 30 % headroom for a tick's burst of writes
            # round it to one core. Memory: 37 MB peak resident with the match gait's database
            # (the bundled motion capture) and 6 demo bots, measured; 250 users add about 5 MB
            # (docs/performance.md, "Slow consumers"), so 128 Mi leaves room.
            requests:
              cpu: "1"
              memory: 128Mi
            # No CPU limit: CFS throttling would stall ticks for whole periods (missed frames);
            # the request reserves the core. Memory is bounded per connection (operations.md).
            limits:
              memory: 256Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
