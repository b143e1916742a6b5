# No replicas here: the HorizontalPodAutoscaler (hpa.yaml) owns the count.
# Every pod holds the whole catalogue (the same read-only volume), so any pod can serve any volume;
# the Ingress keeps each volume's sessions on one pod (consistent hash of ?volume=), where its
# renders are shared and it is resident once. See deploy/README.md for the reasoning.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: slabcast
spec:
  revisionHistoryLimit: 5
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: slabcast
  template:
    metadata:
      labels:
        app.kubernetes.io/name: slabcast
      annotations:
        # Prometheus' kubernetes_sd "pod" role with the usual relabelling reads these. /metrics wants
        # a bearer token: give that scrape job `authorization: {credentials_file: ...}` holding the
        # Secret's metrics-token (annotations cannot carry it; the PodMonitor component does).
        prometheus.io/scrape: "true"
        prometheus.io/port: "8765"
        prometheus.io/path: /metrics
    spec:
      # Sessions reconnect (clients back off from 250 ms); a stopping pod first stops being ready.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: slabcast
      containers:
        - name: slabcast-server
          image: slabcast
          args: ["--config", "/etc/slabcast/slabcast.conf"]
          env:
            # The root file system is read-only: Mesa's shader cache goes to the scratch /tmp.
            - name: XDG_CACHE_HOME
              value: /tmp
          ports:
            - name: http
              containerPort: 8765
              protocol: TCP
          # The port opens once every volume is loaded and uploaded (which can take minutes for a
          # large catalogue): the startup probe allows 10 minutes before liveness takes over.
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 5
            failureThreshold: 120
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          # 200 only once the render service has started and the volumes are resident; 503 while
          # starting or stopping, so no session is sent to a pod that cannot render it.
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/slabcast/slabcast.conf
              subPath: slabcast.conf
              readOnly: true
            - name: token
              mountPath: /etc/slabcast/token
              readOnly: true
            - name: catalog
              mountPath: /data/ct
              readOnly: true
            - name: tmp
              mountPath: /tmp
            # The audit log (slabcast.conf audit-log): ship it from here with a log agent (a sidecar
            # or the node's), or make this volume a PersistentVolumeClaim to keep it with the pod.
            - name: audit
              mountPath: /var/log/slabcast
      volumes:
        - name: config
          configMap:
            name: slabcast-config
        - name: token
          secret:
            secretName: slabcast-token
            defaultMode: 0440
        - name: catalog
          persistentVolumeClaim:
            claimName: slabcast-catalog
            readOnly: true
        - name: tmp
          emptyDir:
            sizeLimit: 256Mi
        - name: audit
          emptyDir:
            sizeLimit: 1Gi
