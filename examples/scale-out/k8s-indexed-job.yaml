# One large picture as a Kubernetes Indexed Job: 12 pods, each renders tile
# $JOB_COMPLETION_INDEX of a 4 × 3 grid into a shared volume; k8s-merge-job.yaml then merges
# them. See docs/scale-out.md.
#
#   docker build -f examples/scale-out/Dockerfile -t illum:latest .   # and push it where the cluster pulls from
#   kubectl apply -f examples/scale-out/k8s-indexed-job.yaml
#   kubectl wait --for=condition=complete --timeout=1h job/illum-poster
#   kubectl apply -f examples/scale-out/k8s-merge-job.yaml
#
# The volume must be writable by pods on several nodes at once (ReadWriteMany, e.g. NFS or
# CephFS); on a one-node cluster (kind, minikube) ReadWriteOnce works too.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: illum-out
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 2Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: illum-poster
spec:
  completionMode: Indexed
  completions: 12          # COLS × ROWS
  parallelism: 4           # pods at once
  backoffLimitPerIndex: 2  # a failed tile is retried on its own (Kubernetes ≥ 1.29)
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: render
          image: illum:latest
          env:
            - name: SCENE
              value: /usr/share/illum/scenes/teapot.toml
            - name: WIDTH
              value: "7680"
            - name: HEIGHT
              value: "4320"
            - name: COLS
              value: "4"
            - name: ROWS
              value: "3"
            - name: PARTS
              value: /out/poster.parts
          command:
            - sh
            - -c
            - |
              set -eu
              region=$(illum-tile "$JOB_COMPLETION_INDEX" "$COLS" "$ROWS" "$WIDTH" "$HEIGHT")
              mkdir -p "$PARTS"
              illum render "$SCENE" --threads 4 --width "$WIDTH" --height "$HEIGHT" \
                --region "$region" -o "$PARTS/part-$JOB_COMPLETION_INDEX.png"
          resources:
            requests:
              cpu: "4"
              memory: 1Gi
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: illum-out
