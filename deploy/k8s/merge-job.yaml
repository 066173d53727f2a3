# Joins the shards of mppi-generate into /out/primitives.db (mppi-db merge: no duplicates,
# provenance kept, integrity checked), after the generation Job has completed.
apiVersion: batch/v1
kind: Job
metadata:
  name: mppi-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: mppi-server:cpu
          command: ["/bin/sh", "-c"]
          args:
            - mppi-db --db /out/primitives.db merge /out/shard-*.db
          volumeMounts:
            - {name: out, mountPath: /out}
      volumes:
        - name: out
          persistentVolumeClaim: {claimName: mppi-primitives}
