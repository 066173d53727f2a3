# mppi-server on Kubernetes, behind a headless Service so that clients balance
# on their own (gRPC round_robin over the Service's A records: dns:///mppi-server.<ns>.svc:50051)
# and a session stays on the pod that accepted its stream. Readiness is gRPC's health service
# (grpc.health.v1, which mppi-server serves), so a pod gets drones only once it answers.
# The image is the project's CPU image (deploy/container/Containerfile, target cpu; `args` replace
# its default flags). There is no CUDA image yet (docs/operations.md, "Containers"): one built on
# NVIDIA's runtime images would run here unchanged with `limits: {nvidia.com/gpu: 1}` added, the
# server's --backend=auto then taking the GPU. The primitive database comes from the generation
# job's volume (generate-job.yaml), read-only: several pods share it, so none prepares missions
# (PrepareMission answers FAILED_PRECONDITION saying the file cannot be written) and each reads
# the file as it is (no -shm can be made in a read-only folder; docs/operations.md).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mppi-server
  labels: {app.kubernetes.io/name: mppi-server}
spec:
  replicas: 3
  selector:
    matchLabels: {app.kubernetes.io/name: mppi-server}
  template:
    metadata:
      labels: {app.kubernetes.io/name: mppi-server}
    spec:
      terminationGracePeriodSeconds: 10
      containers:
        - name: mppi-server
          image: mppi-server:cpu
          args:
            - --listen=0.0.0.0:50051
            - --backend=auto
            - --primitive-db=/data/primitives.db
            - --metrics=0.0.0.0:9464
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 2
            failureThreshold: 2
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            failureThreshold: 3
          resources:
            requests: {cpu: "4", memory: 2Gi}
          volumeMounts:
            - {name: primitives, mountPath: /data, readOnly: true}
      volumes:
        - name: primitives
          persistentVolumeClaim: {claimName: mppi-primitives, readOnly: true}
---
apiVersion: v1
kind: Service
metadata:
  name: mppi-server
  labels: {app.kubernetes.io/name: mppi-server}
spec:
  clusterIP: None  # headless: DNS answers every ready pod, the client balances
  selector: {app.kubernetes.io/name: mppi-server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
    - {name: metrics, port: 9464, targetPort: metrics}
