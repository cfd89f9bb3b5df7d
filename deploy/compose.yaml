# NATS, two splatcast-server nodes and HAProxy in front (WebSocket/HTTP on :8080, gRPC on :50051).
#   printf '%s' "$(head -c 32 /dev/urandom | base64)" > deploy/token-secret
#   docker compose -f deploy/compose.yaml up --build
# No container engine runs on the development machines; tests/server/test_cluster.cpp starts the
# same topology (nats-server + two nodes) as plain processes.
services:
  nats:
    image: nats:2.9
    command: ["-m", "8222"]
    healthcheck:
      test: ["CMD", "wget", "-qO-", "http://localhost:8222/healthz"]
      interval: 5s
  server-a: &server
    build: {context: .., dockerfile: deploy/Dockerfile}
    image: splatcast-server
    command: ["--config", "/etc/splatcast/server.json", "--node-id", "server-a"]
    secrets: [splatcast-token-secret]
    depends_on: [nats]
    healthcheck:
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /readyz HTTP/1.0\\r\\n\\r\\n' >&3 && grep -q ready <&3"]
      interval: 5s
  server-b:
    <<: *server
    command: ["--config", "/etc/splatcast/server.json", "--node-id", "server-b"]
  lb:
    image: haproxy:2.6
    volumes: ["./haproxy.cfg:/usr/local/etc/haproxy/haproxy.cfg:ro"]
    ports: ["8080:8080", "50051:50051"]
    depends_on: [server-a, server-b]
secrets:
  splatcast-token-secret:
    file: ./token-secret
