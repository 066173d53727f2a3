# Primitive generation as an Indexed Job: pod i of the completions solves the seeds i mod n
# (`mppi-db generate --shard i/n`) into its own shard file on a shared volume; merge-job.yaml
# joins them once this Job is complete (kubectl wait --for=condition=complete job/mppi-generate).
# The Slurm equivalent is deploy/slurm/. n appears twice below (completions and --shard): keep
# them equal.
apiVersion: batch/v1
kind: Job
metadata:
  name: mppi-generate
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: generate
          image: mppi-server:cpu
          command: ["/bin/sh", "-c"]
          args:
            - >-
              mppi-db --db /out/shard-$JOB_COMPLETION_INDEX.db init --model thesis-sim &&
              mppi-db --db /out/shard-$JOB_COMPLETION_INDEX.db generate --model thesis-sim
              --count 16000 --first-seed 1 --shard $JOB_COMPLETION_INDEX/16 --jobs 4
          resources:
            requests: {cpu: "4", memory: 2Gi}
          volumeMounts:
            - {name: out, mountPath: /out}
      volumes:
        - name: out
          persistentVolumeClaim: {claimName: mppi-primitives}
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mppi-primitives
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests: {storage: 10Gi}
