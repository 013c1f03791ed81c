# The room-affine gateway on Kubernetes: ingress-nginx with the same routing as
# docker/nginx/embody-gateway.conf.in, so a local session and a cluster route the same way.
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: embody
  annotations:
    # Every member of a room reaches one pod: ingress-nginx hashes the upgrade URL's ?room=
    # (docs/protocol.md §1) with a consistent hash over the Service's endpoints.
    nginx.ingress.kubernetes.io/upstream-hash-by: "$arg_room"
    # Long-lived WebSockets (ingress-nginx passes the upgrade itself): the defaults of 60 s would
    # cut a quiet observer. The servers close idle clients themselves (4902).
    nginx.ingress.kubernetes.io/proxy-read-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-send-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-connect-timeout: "2"
    nginx.ingress.kubernetes.io/proxy-buffering: "off"
    # A draining pod refuses the upgrade: try the room's next pod on the ring.
    nginx.ingress.kubernetes.io/proxy-next-upstream: "error timeout http_502 http_503"
    nginx.ingress.kubernetes.io/proxy-next-upstream-tries: "3"
spec:
  ingressClassName: nginx
  tls:
    - hosts: [embody.example.org]
      secretName: embody-tls  # wss:// for headsets (docs/protocol.md §10)
  rules:
    - host: embody.example.org
      http:
        paths:
          - path: /
            pathType: Prefix
            backend:
              service:
                name: embody-server
                port:
                  name: ws
