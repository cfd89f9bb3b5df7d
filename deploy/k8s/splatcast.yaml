# splatcast-server nodes behind one Service. Create the token secret first:
#   kubectl create secret generic splatcast-token-secret --from-literal=secret="$(head -c 32 /dev/urandom | base64)"
apiVersion: v1
kind: ConfigMap
metadata: {name: splatcast-server}
data:
  server.json: |
    {
      "avatars": "/var/lib/splatcast/avatars",
      "bind": "0.0.0.0",
      "http-port": 8080,
      "grpc-port": 50051,
      "secret-file": "/run/secrets/splatcast/secret",
      "nats": "nats://nats:4222",
      "log-level": "info"
    }
---
apiVersion: apps/v1
kind: Deployment
metadata: {name: splatcast-server, labels: {app: splatcast-server}}
spec:
  replicas: 2
  selector: {matchLabels: {app: splatcast-server}}
  template:
    metadata: {labels: {app: splatcast-server}}
    spec:
      terminationGracePeriodSeconds: 15  # SIGTERM drains within ~6 s
      initContainers:
        - name: wait-for-nats
          image: busybox:1.36
          command: ["sh", "-c", "until nc -z nats 4222; do sleep 1; done"]
      containers:
        - name: server
          image: splatcast-server:latest
          args: ["--config", "/etc/splatcast/server.json"]
          env:
            - name: POD_NAME
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
          ports: [{containerPort: 8080, name: http}, {containerPort: 50051, name: grpc}]
          readinessProbe: {httpGet: {path: /readyz, port: http}, periodSeconds: 2, failureThreshold: 1}
          livenessProbe: {httpGet: {path: /healthz, port: http}, periodSeconds: 10, failureThreshold: 3}
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {memory: 1Gi}
          volumeMounts:
            - {name: config, mountPath: /etc/splatcast, readOnly: true}
            - {name: token-secret, mountPath: /run/secrets/splatcast, readOnly: true}
      volumes:
        - name: config
          configMap: {name: splatcast-server}
        - name: token-secret
          secret: {secretName: splatcast-token-secret}
---
apiVersion: v1
kind: Service
metadata: {name: splatcast-server}
spec:
  selector: {app: splatcast-server}
  # Sessions are long-lived: the Service spreads new connections; NATS joins the rooms.
  ports:
    - {name: http, port: 8080, targetPort: http}
    - {name: grpc, port: 50051, targetPort: grpc}
