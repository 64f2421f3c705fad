# A campaign as a Kubernetes Indexed Job: N pods, each running one shard (its index from
# JOB_COMPLETION_INDEX) into a shared ReadWriteMany volume. A pod that dies is retried by the Job
# controller with the same index, and `--resume` finishes its shard. When the Job completes,
# apply campaign-check.yaml (a Job running `airdrop status /data/out`) to confirm every run_id is
# present exactly once.
#
# Replace the image with one that has the `airdrop` binary and the campaign file (e.g. built
# with `cargo build --release` and copied into a debian:bookworm-slim image).
apiVersion: batch/v1
kind: Job
metadata:
  name: airdrop-campaign
spec:
  completionMode: Indexed
  completions: 8          # number of shards
  parallelism: 8
  backoffLimitPerIndex: 3 # retry a dead shard on its own
  maxFailedIndexes: 8
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: airdrop
          image: registry.example.org/airdrop-mc:latest
          command: ["airdrop", "run", "/campaigns/heavy-cargo-dispersion.toml",
                    "--out", "/data/out", "--shard", "env", "--shard-count", "8", "--resume", "--quiet"]
          resources:
            requests: { cpu: "1", memory: "512Mi" }
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: airdrop-campaign-data   # ReadWriteMany
