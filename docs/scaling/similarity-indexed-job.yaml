# cqhb similarity as a Kubernetes Indexed Job: pod I (JOB_COMPLETION_INDEX,
# 0-based) computes shard I/N into /work/shards/I on a ReadWriteMany volume
# that every pod mounts; /work/cache holds the eigenbases they share.
# N is `completions` and must equal SHARDS. Once the Job is complete,
# apply similarity-merge-job.yaml:
#
#   kubectl apply -f docs/scaling/similarity-indexed-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/cqhb-similarity
#   kubectl apply -f docs/scaling/similarity-merge-job.yaml
#
# A pod that fails is retried (backoffLimitPerIndex) with the same index and
# so the same --out: it resumes from the pairs it had finished.
# MESHES lists the mesh files (paths under /work, one per line, no
# whitespace); ARGS holds more flags, the same for every pod (e.g.
# "--landmarks A.vts B.vts ... --landmarks-one-based").
apiVersion: batch/v1
kind: Job
metadata:
  name: cqhb-similarity
spec:
  completionMode: Indexed
  completions: 100
  parallelism: 100
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: registry.example/cqhb:0.1.0
          env:
            - name: SHARDS
              value: "100"
            - name: MESHES
              value: /work/meshes.txt
            - name: WORK
              value: /work
            - name: ARGS
              value: ""
          resources:
            requests:
              cpu: "32"
              memory: 16Gi
          command: ["/bin/sh", "-c"]
          args:
            - |
              # BEGIN shard command
              set -eu
              set -f
              exec cqhb similarity $(cat "$MESHES") $ARGS --quiet \
                --cache "$WORK/cache" \
                --shard "$JOB_COMPLETION_INDEX/$SHARDS" \
                --out "$WORK/shards/$JOB_COMPLETION_INDEX"
              # END shard command
          volumeMounts:
            - name: work
              mountPath: /work
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: cqhb-work
