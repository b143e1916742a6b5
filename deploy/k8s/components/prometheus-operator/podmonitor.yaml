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
      # A server with tokens answers /metrics only to Authorization: Bearer with one of them: the
      # Secret's metrics-token key holds the bare token of its "metrics" line (deploy/README.md).
      authorization:
        type: Bearer
        credentials:
          name: slabcast-token
          key: metrics-token
