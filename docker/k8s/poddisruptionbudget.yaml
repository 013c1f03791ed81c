# Voluntary disruptions (node drains, upgrades) take one server at a time, so at most one
# server's rooms are moving (and re-forming on their new pods) at once.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: embody-server
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: embody-server
