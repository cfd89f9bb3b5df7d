# A single NATS server for the cluster (core NATS only; see docs/decisions.md on JetStream).
apiVersion: apps/v1
kind: Deployment
metadata: {name: nats, labels: {app: nats}}
spec:
  replicas: 1
  selector: {matchLabels: {app: nats}}
  template:
    metadata: {labels: {app: nats}}
    spec:
      containers:
        - name: nats
          image: nats:2.9
          args: ["-m", "8222"]
          ports: [{containerPort: 4222, name: client}, {containerPort: 8222, name: monitor}]
          readinessProbe: {httpGet: {path: /healthz, port: 8222}, periodSeconds: 5}
          livenessProbe: {httpGet: {path: /healthz, port: 8222}, periodSeconds: 10}
---
apiVersion: v1
kind: Service
metadata: {name: nats}
spec:
  selector: {app: nats}
  ports: [{name: client, port: 4222, targetPort: 4222}]
