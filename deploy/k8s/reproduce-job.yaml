# The paper's experiment as a Kubernetes Indexed Job of 16 shards, and a
# merge Job to apply once it has completed (docs/model.md §6, "Shards").
#
# Expects: an image `qosnav:latest` with the workspace at /qosnav and
# `xtask` built (`cargo build --release -p xtask`, binary at
# /qosnav/target/release/xtask), and a ReadWriteMany volume claim
# `qosnav-results` that every pod mounts at /results.
#   kubectl apply -f deploy/k8s/reproduce-job.yaml -l step=shards
#   kubectl wait --for=condition=complete job/qosnav-reproduce --timeout=2h
#   kubectl apply -f deploy/k8s/reproduce-job.yaml -l step=merge
# (Applying the file whole starts the merge at once, and it fails for want
# of shards: apply the two steps by their labels.)
# Pods that fail are retried by the Job; a retried index finds its shard's
# files complete and skips it. --shard-count must equal `completions`.
apiVersion: batch/v1
kind: Job
metadata:
  name: qosnav-reproduce
  labels: {app: qosnav, step: shards}
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 2
  template:
    metadata:
      labels: {app: qosnav, step: shards}
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: qosnav:latest
          workingDir: /qosnav
          # --shard auto reads JOB_COMPLETION_INDEX, set by the Indexed Job.
          command: ["target/release/xtask", "reproduce", "--trials", "1000",
                    "--shard", "auto", "--shard-count", "16",
                    "--out", "/results/shards"]
          env:
            - {name: RAYON_NUM_THREADS, value: "2"}
          resources:
            requests: {cpu: "2", memory: 512Mi}
            limits: {memory: 1Gi}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: qosnav-results}
---
# The merge: apply after the Job above has completed (kubectl wait, or an
# Argo/Tekton step); it refuses to write anything if a shard is missing.
apiVersion: batch/v1
kind: Job
metadata:
  name: qosnav-merge
  labels: {app: qosnav, step: merge}
spec:
  backoffLimit: 1
  template:
    metadata:
      labels: {app: qosnav, step: merge}
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: qosnav:latest
          workingDir: /qosnav
          command: ["target/release/xtask", "merge", "/results/shards",
                    "--out", "/results/reproduce"]
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: qosnav-results}
