# For clusters with the Prometheus Operator: a PodMonitor for the pods' /metrics (the pods' prometheus.io
# annotations serve a plain Prometheus). Add to an overlay's components.
apiVersion: kustomize.config.k8s.io/v1alpha1
kind: Component
resources:
  - podmonitor.yaml
