# splatcast-server image: built on Debian 12 with the project's own dependency script, run on
# Debian 12 slim with only the runtime libraries. Build from the repository root:
#   docker build -f deploy/Dockerfile -t splatcast-server .
FROM debian:12 AS build
WORKDIR /src
COPY . .
RUN bash deploy/install-deps.sh --build-only \
 && cmake --preset release -DSPLATCAST_BUILD_TESTS=OFF -DSPLATCAST_BUILD_BENCH=OFF \
 && cmake --build --preset release --target splatcast-server splatcast \
 && build/release/bin/splatcast make-demo -o /avatars/demo.sca

FROM debian:12-slim
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libspdlog1.10 libfmt9 libnats3.4 liburing2 libpng16-16 zlib1g ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 splatcast
COPY --from=build /src/build/release/bin/splatcast-server /src/build/release/bin/splatcast /usr/local/bin/
COPY --from=build /avatars /var/lib/splatcast/avatars
COPY --from=build /src/deploy/server.json /etc/splatcast/server.json
COPY --from=build /src/client-web /usr/share/splatcast/web
USER splatcast
EXPOSE 8080 50051
# The token secret comes from a mounted file (see compose.yaml and k8s/); without one the server
# would refuse to bind 0.0.0.0.
ENTRYPOINT ["splatcast-server", "--config", "/etc/splatcast/server.json"]
