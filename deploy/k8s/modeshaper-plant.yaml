# One simulated plant publishing PlantState (uses the ConfigMap of modeshaperd.yaml).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: modeshaper-plant
  labels:
    app.kubernetes.io/name: modeshaper-plant
    app.kubernetes.io/part-of: modeshaper
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: modeshaper-plant
  template:
    metadata:
      labels:
        app.kubernetes.io/name: modeshaper-plant
        app.kubernetes.io/part-of: modeshaper
    spec:
      hostNetwork: true
      dnsPolicy: ClusterFirstWithHostNet
      terminationGracePeriodSeconds: 10
      securityContext:
        runAsUser: 10001
        runAsGroup: 10001
        runAsNonRoot: true
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: plant
          image: localhost/modeshaper:latest
          imagePullPolicy: IfNotPresent
          command: ["/usr/local/bin/modeshaper-plant"]
          args: ["--plant-id", "plant-1", "--rate", "1000"]
          env:
            - name: MODESHAPER_DDS_DOMAIN
              value: "0"
            - name: MODESHAPER_DDS_PROFILES
              value: /etc/modeshaper/fastdds/modeshaper.xml
          resources:
            # A whole CPU keeps the 1 kHz loop's jitter low (Guaranteed QoS with the CPU
            # manager's static policy pins it).
            requests:
              cpu: "1"
              memory: 128Mi
            limits:
              cpu: "1"
              memory: 128Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/modeshaper/fastdds/modeshaper.xml
              subPath: modeshaper.xml
              readOnly: true
            - name: shm
              mountPath: /dev/shm
      volumes:
        - name: config
          configMap:
            name: modeshaper-fastdds
        - name: shm
          emptyDir:
            medium: Memory
            sizeLimit: 16Mi
