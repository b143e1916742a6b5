# The catalogue: CT volumes (DICOM folders, NIfTI, NRRD) every pod reads at start-up, read-only and
# shared (ReadOnlyMany: NFS, CephFS, a cloud file share). Fill it out of band; pods load what it holds.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: slabcast-catalog
spec:
  accessModes: [ReadOnlyMany]
  resources:
    requests:
      storage: 100Gi
