# The merge of the shards of similarity-indexed-job.yaml into /work/result,
# applied once that Job is complete. It reads only the shard folders and
# refuses a missing, duplicate or foreign shard, naming it.
apiVersion: batch/v1
kind: Job
metadata:
  name: cqhb-similarity-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example/cqhb:0.1.0
          env:
            - name: SHARDS
              value: "100"
            - name: WORK
              value: /work
          resources:
            requests:
              cpu: "1"
              memory: 4Gi
          command: ["/bin/sh", "-c"]
          args:
            - |
              # BEGIN merge command
              set -eu
              dirs=""
              i=0
              while [ "$i" -lt "$SHARDS" ]; do
                dirs="$dirs $WORK/shards/$i"
                i=$((i + 1))
              done
              exec cqhb similarity --merge $dirs --out "$WORK/result"
              # END merge command
          volumeMounts:
            - name: work
              mountPath: /work
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: cqhb-work
