# Every request is CPU-bound math with no I/O, so CPU utilisation is the load signal.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: versor
  labels:
    app.kubernetes.io/name: versor
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: versor
  minReplicas: 3
  maxReplicas: 20
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      # Scale down slowly: a pod that goes away costs its clients a reconnect.
      stabilizationWindowSeconds: 300
