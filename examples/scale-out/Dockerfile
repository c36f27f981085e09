# The image the Kubernetes example runs: the illum binary, the example scenes and tile.sh.
# Build from the repository root:
#   docker build -f examples/scale-out/Dockerfile -t illum:latest .
FROM rust:1.85-slim-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked -p illum-cli

FROM debian:bookworm-slim
COPY --from=build /src/target/release/illum /usr/local/bin/illum
COPY --from=build /src/examples/scale-out/tile.sh /usr/local/bin/illum-tile
COPY --from=build /src/scenes /usr/share/illum/scenes
COPY --from=build /src/examples/scale-out/sphere.toml /usr/share/illum/scenes/sphere.toml
RUN chmod +x /usr/local/bin/illum-tile
WORKDIR /out
CMD ["illum", "--help"]
