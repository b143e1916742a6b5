# The pods' port; ingress-nginx reads the Service's endpoints and balances over the pods itself.
apiVersion: v1
kind: Service
metadata:
  name: slabcast
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: slabcast
  ports:
    - name: http
      port: 8765
      targetPort: http
      protocol: TCP
