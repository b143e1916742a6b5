# slabcast on Kubernetes: the parts every cluster shares. Build an overlay, not this:
#   kubectl kustomize deploy/k8s/overlays/cpu    (or overlays/gpu)
# Created outside git, before applying (no token ever goes into a manifest): the token file (lines of
# NAME:TOKEN, one name per reader or service, and one named metrics) and, for Prometheus, the bare
# token of the metrics line:
#   kubectl create secret generic slabcast-token --from-file=token=/path/to/tokens \
#     --from-literal=metrics-token="$(sed -n 's/^metrics://p' /path/to/tokens)"
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/name: slabcast
      app.kubernetes.io/component: render-server
    includeSelectors: true
resources:
  - deployment.yaml
  - service.yaml
  - ingress.yaml
  - pdb.yaml
  - hpa.yaml
  - catalog-pvc.yaml
# The server's configuration file (keys: slabcast-server's long option names), mounted at
# /etc/slabcast/slabcast.conf; the generated name changes with its content, so a change rolls the pods.
configMapGenerator:
  - name: slabcast-config
    files:
      - slabcast.conf
