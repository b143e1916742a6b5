# slabcast on CPU nodes: the native SIMD renderer (deploy/container/Containerfile.cpu).
#   kubectl kustomize deploy/k8s/overlays/cpu | kubectl apply -f -
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../../base
# With the Prometheus Operator, scrape through a PodMonitor as well as the pod annotations:
# components:
#   - ../../components/prometheus-operator
images:
  - name: slabcast
    newName: registry.example.org/slabcast-cpu
    newTag: "0.1.0"
patches:
  - path: deployment-cpu.yaml
