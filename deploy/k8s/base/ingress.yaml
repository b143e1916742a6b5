# Two Ingresses for ingress-nginx, because its annotations apply per Ingress: the websocket endpoint
# is placed by volume, everything else is balanced ordinarily.
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: slabcast-stream
  annotations:
    # Consistent hash of ?volume=ID over the pods: every session of a volume goes to one pod, and a
    # pod that leaves moves only its own volumes.
    nginx.ingress.kubernetes.io/upstream-hash-by: "$arg_volume"
    # Websockets: a reader may look at one image for a long time; do not close idle sessions.
    nginx.ingress.kubernetes.io/proxy-read-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-send-timeout: "3600"
    nginx.ingress.kubernetes.io/proxy-connect-timeout: "2"
    nginx.ingress.kubernetes.io/proxy-buffering: "off"
    # The handshake is HTTP: a pod that is full or not ready (503) or lacks the volume (404) lets
    # ingress-nginx try the next pod.
    nginx.ingress.kubernetes.io/proxy-next-upstream: "error timeout http_502 http_503 http_404"
    nginx.ingress.kubernetes.io/proxy-next-upstream-tries: "3"
spec:
  ingressClassName: nginx
  tls:
    - hosts: [slabcast.example.org]
      secretName: slabcast-tls
  rules:
    - host: slabcast.example.org
      http:
        paths:
          - path: /stream
            pathType: Exact
            backend:
              service:
                name: slabcast
                port:
                  name: http
---
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: slabcast-http
  annotations:
    nginx.ingress.kubernetes.io/proxy-next-upstream: "error timeout http_502 http_503"
spec:
  ingressClassName: nginx
  tls:
    - hosts: [slabcast.example.org]
      secretName: slabcast-tls
  rules:
    - host: slabcast.example.org
      http:
        paths:
          - path: /
            pathType: Prefix
            backend:
              service:
                name: slabcast
                port:
                  name: http
