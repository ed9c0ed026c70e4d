# Prometheus from Debian bookworm for compose.yaml's `monitoring` profile, so that it runs where
# no registry is reachable (the official prom/prometheus image works as well: set
# COUAV_PROMETHEUS_IMAGE=prom/prometheus and skip the build). Scrapes
# metrics_collector:9464/metrics with deploy/prometheus.yml, mounted at run time.
FROM debian:bookworm-slim
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends prometheus \
 && rm -rf /var/lib/apt/lists/* \
 && chown prometheus:prometheus /var/lib/prometheus
# Debian's package made the system user `prometheus`; it runs as that user, not root, and owns
# /var/lib/prometheus, the TSDB (a named volume in compose.yaml, created with that owner).
USER prometheus
EXPOSE 9090
ENTRYPOINT ["/usr/bin/prometheus", "--config.file=/etc/prometheus/prometheus.yml", \
            "--storage.tsdb.path=/var/lib/prometheus", "--web.listen-address=0.0.0.0:9090"]
