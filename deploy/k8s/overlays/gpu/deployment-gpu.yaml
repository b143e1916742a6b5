# One GPU a pod; the renderer is GL through EGL on it (--backend gl --gl egl: fail at start-up rather
# than fall back to a CPU renderer the pod has no cores for).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: slabcast
spec:
  template:
    spec:
      nodeSelector:
        nvidia.com/gpu.present: "true"
      tolerations:
        - key: nvidia.com/gpu
          operator: Exists
          effect: NoSchedule
      containers:
        - name: slabcast-server
          args: ["--config", "/etc/slabcast/slabcast.conf", "--backend", "gl", "--gl", "egl"]
          env:
            - name: NVIDIA_DRIVER_CAPABILITIES
              value: graphics,compute,utility
          resources:
            requests:
              cpu: "4"
              memory: 16Gi
            limits:
              nvidia.com/gpu: 1
              memory: 16Gi
