# One ClusterIP Service over every embody-server pod. The Ingress does not balance through the
# Service's virtual IP: ingress-nginx reads its endpoints and hashes ?room= over them itself.
apiVersion: v1
kind: Service
metadata:
  name: embody-server
  labels:
    app.kubernetes.io/name: embody-server
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: embody-server
  ports:
    - name: ws
      port: 8080
      targetPort: ws
    - name: metrics
      port: 9090
      targetPort: metrics
