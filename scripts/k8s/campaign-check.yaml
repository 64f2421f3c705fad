# Completeness check of a campaign written by campaign-job.yaml: apply it once that Job has
# completed; its log lists missing and failed run_ids and the summary (exit 0 = complete).
apiVersion: batch/v1
kind: Job
metadata:
  name: airdrop-campaign-check
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: status
          image: registry.example.org/airdrop-mc:latest
          command: ["airdrop", "status", "/data/out"]
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: airdrop-campaign-data
