# Scrape mppi-server's /metrics (default 127.0.0.1:9464).
global:
  scrape_interval: 5s
rule_files:
  - mppi_rules.yml
scrape_configs:
  - job_name: mppi-server
    static_configs:
      - targets: ["127.0.0.1:9464"]
