apiVersion: monitoring.coreos.com/v1
kind: PodMonitor
metadata:
  name: slabcast
spec:
  selector:
    matchLabels:
      app.kubernetes.io/name: slabcast
  podMetricsEndpoints:
    - port: http
      path: /metrics
      interval: 15s
