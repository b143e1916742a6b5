# A voluntary disruption (node drain, upgrade) takes one pod at a time: its sessions reconnect to the
# next pod on the hash ring while the others keep theirs.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: slabcast
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: slabcast
