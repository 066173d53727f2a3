groups:
  - name: mppi
    rules:
      - record: mppi:solve_duration_seconds:p99_1m
        expr: histogram_quantile(0.99, sum by (le, backend) (rate(mppi_solve_duration_seconds_bucket[1m])))
      - record: mppi:control_latency_seconds:p99_1m
        expr: histogram_quantile(0.99, sum by (le) (rate(mppi_control_latency_seconds_bucket[1m])))
      - alert: MppiDeadlineMisses
        expr: rate(mppi_deadline_misses_total[1m]) > 1
        for: 1m
        annotations:
          summary: "MPPI iterations exceed the control period (more than 1/s for a minute)"
      - alert: MppiRejectedRequests
        expr: rate(mppi_rejected_requests_total[5m]) > 0.1
        for: 5m
        annotations:
          summary: "Clients keep sending invalid requests"
