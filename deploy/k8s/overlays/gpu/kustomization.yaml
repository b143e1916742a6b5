# slabcast on NVIDIA GPU nodes: GL through EGL on the GPU (deploy/container/Containerfile.gpu). Needs
# the NVIDIA device plugin (nvidia.com/gpu) and the container toolkit, which mounts the driver's EGL
# library when NVIDIA_DRIVER_CAPABILITIES includes graphics.
#   kubectl kustomize deploy/k8s/overlays/gpu | kubectl apply -f -
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../../base
# components:
#   - ../../components/prometheus-operator
images:
  - name: slabcast
    newName: registry.example.org/slabcast-gpu
    newTag: "0.1.0"
patches:
  - path: deployment-gpu.yaml
