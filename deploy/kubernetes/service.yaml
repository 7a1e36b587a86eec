# Two Services over the same pods. HTTP/1.1 is balanced per connection by kube-proxy, which
# suits short requests; gRPC runs every call of a client over one HTTP/2 connection, so
# kube-proxy alone pins a client to one pod: use an L7 balancer that understands h2c
# (appProtocol kubernetes.io/h2c tells ingress controllers and meshes), or the headless
# Service below with client-side round_robin (deploy/grpc-service-config.json).
apiVersion: v1
kind: Service
metadata:
  name: versor-http
  labels:
    app.kubernetes.io/name: versor
spec:
  selector:
    app.kubernetes.io/name: versor
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
      appProtocol: http
---
apiVersion: v1
kind: Service
metadata:
  name: versor-grpc
  labels:
    app.kubernetes.io/name: versor
spec:
  selector:
    app.kubernetes.io/name: versor
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
---
# Headless: DNS answers every ready pod's address, for clients that balance per call
# (grpc target dns:///versor-grpc-headless:50051 with round_robin).
apiVersion: v1
kind: Service
metadata:
  name: versor-grpc-headless
  labels:
    app.kubernetes.io/name: versor
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: versor
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
