# Scales on how busy the render workers are, not on CPU (a GPU server's CPU idles while its GPU is
# saturated). It reads the server's slabcast_worker_busy_seconds_total (seconds each render worker
# spent rendering and uploading; proto/metrics.json, which ctest MetricNamesTest checks these
# names against) through a prometheus-adapter rule that serves, per pod,
#   slabcast_render_busy_ratio = sum by (pod) (rate(slabcast_worker_busy_seconds_total[1m])) / workers
# (0..1; deploy/README.md has the rule). Scaling down ends sessions (they reconnect), so it is slow.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: slabcast
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: slabcast
  minReplicas: 2
  maxReplicas: 12
  metrics:
    - type: Pods
      pods:
        metric:
          name: slabcast_render_busy_ratio
        target:
          type: AverageValue
          averageValue: 700m
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 60
      policies:
        - type: Pods
          value: 2
          periodSeconds: 120
    scaleDown:
      stabilizationWindowSeconds: 900
      policies:
        - type: Pods
          value: 1
          periodSeconds: 600
