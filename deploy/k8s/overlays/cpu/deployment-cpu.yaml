# The CPU renderer uses every core it is given (oneTBB): give it whole cores, and memory for the
# catalogue (each volume is held once, 16-bit) plus the pairs in flight.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: slabcast
spec:
  template:
    spec:
      containers:
        - name: slabcast-server
          args: ["--config", "/etc/slabcast/slabcast.conf", "--backend", "cpu"]
          resources:
            requests:
              cpu: "8"
              memory: 16Gi
            limits:
              memory: 16Gi
