# versor: stateless, so replicas are interchangeable and the HorizontalPodAutoscaler
# (hpa.yaml) sets their number. Memory figures follow docs/deploy.md ("Memory").
apiVersion: apps/v1
kind: Deployment
metadata:
  name: versor
  labels:
    app.kubernetes.io/name: versor
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: versor
  strategy:
    type: RollingUpdate
    rollingUpdate:
      # Never below the wanted count during a rollout: a new pod is ready before an old one goes.
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: versor
    spec:
      # preStop sleep (5 s) + HTTP/gRPC drain (gRPC stops after its 10 s drain timeout at the
      # latest; HTTP requests are capped by the 30 s request timeout) fits well inside 45 s.
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 65532
        runAsGroup: 65532
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: versor
          image: versor:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          env:
            - name: VERSOR_HTTP_ADDR
              value: "0.0.0.0:8080"
            - name: VERSOR_GRPC_ADDR
              value: "0.0.0.0:50051"
            - name: VERSOR_LOG_JSON
              value: "true"
            # Long-lived gRPC clients reconnect every 5 min, so new replicas get their share.
            - name: VERSOR_GRPC_MAX_CONNECTION_AGE_SECS
              value: "300"
            - name: VERSOR_GRPC_MAX_CONNECTION_AGE_GRACE_SECS
              value: "30"
            # One request's body is held whole in memory: the limit below must cover it.
            - name: VERSOR_MAX_BODY_BYTES
              value: "16777216"
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
            - name: grpc
              containerPort: 50051
              protocol: TCP
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            failureThreshold: 3
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 2
            failureThreshold: 1
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 1
            failureThreshold: 30
          lifecycle:
            # Endpoints are removed asynchronously after the pod is marked terminating: keep
            # serving for a few seconds so balancers stop sending before the listener closes.
            preStop:
              sleep:
                seconds: 5
          resources:
            requests:
              cpu: 500m
              memory: 128Mi
            limits:
              memory: 512Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
