# After job/illum-poster (k8s-indexed-job.yaml) has completed: merge its 12 parts into
# /out/poster.png on the same volume. `illum merge` refuses parts that overlap, leave a gap or
# come from another scene, naming them, so a wrong set of parts fails here and not in a viewer.
#
#   kubectl apply -f examples/scale-out/k8s-merge-job.yaml
#   kubectl logs job/illum-poster-merge
apiVersion: batch/v1
kind: Job
metadata:
  name: illum-poster-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: illum:latest
          env:
            - name: PARTS
              value: /out/poster.parts
          command:
            - sh
            - -c
            - illum merge "$PARTS"/part-*.png -o /out/poster.png
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: illum-out
