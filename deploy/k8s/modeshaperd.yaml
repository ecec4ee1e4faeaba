# modeshaper design servers: a StatefulSet, one SQLite job store (PVC) per replica.
# kubectl apply -f deploy/k8s/modeshaperd.yaml   (see deploy/k8s/README.md for discovery)
apiVersion: v1
kind: ConfigMap
metadata:
  name: modeshaper-fastdds
  labels:
    app.kubernetes.io/part-of: modeshaper
data:
  # The cluster variant of deploy/fastdds/modeshaper.xml: UDPv4 on every interface (pods do not
  # share /dev/shm), multicast discovery, the same endpoint profiles.
  modeshaper.xml: |
    <?xml version="1.0" encoding="UTF-8" ?>
    <dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
      <profiles>
        <transport_descriptors>
          <transport_descriptor>
            <transport_id>modeshaper.udp</transport_id>
            <type>UDPv4</type>
          </transport_descriptor>
        </transport_descriptors>
        <participant profile_name="modeshaper.participant" is_default_profile="true">
          <rtps>
            <useBuiltinTransports>false</useBuiltinTransports>
            <userTransports><transport_id>modeshaper.udp</transport_id></userTransports>
            <builtin>
              <discovery_config>
                <leaseDuration><sec>6</sec></leaseDuration>
                <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
              </discovery_config>
            </builtin>
          </rtps>
        </participant>
        <data_writer profile_name="modeshaper.request_writer">
          <qos>
            <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec></max_blocking_time></reliability>
            <durability><kind>VOLATILE</kind></durability>
            <publishMode><kind>SYNCHRONOUS</kind></publishMode>
          </qos>
          <topic>
            <historyQos><kind>KEEP_ALL</kind></historyQos>
            <resourceLimitsQos><max_samples>200000</max_samples><max_instances>100000</max_instances><max_samples_per_instance>2</max_samples_per_instance></resourceLimitsQos>
          </topic>
          <times><heartbeatPeriod><sec>0</sec><nanosec>4000000</nanosec></heartbeatPeriod></times>
        </data_writer>
        <data_reader profile_name="modeshaper.request_reader">
          <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
          <topic>
            <historyQos><kind>KEEP_ALL</kind></historyQos>
            <resourceLimitsQos><max_samples>200000</max_samples><max_instances>100000</max_instances><max_samples_per_instance>2</max_samples_per_instance></resourceLimitsQos>
          </topic>
        </data_reader>
        <data_writer profile_name="modeshaper.state_writer">
          <qos>
            <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec></max_blocking_time></reliability>
            <durability><kind>TRANSIENT_LOCAL</kind></durability>
            <publishMode><kind>SYNCHRONOUS</kind></publishMode>
          </qos>
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
            <resourceLimitsQos><max_samples>200000</max_samples><max_instances>200000</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos>
          </topic>
          <times><heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod></times>
        </data_writer>
        <data_reader profile_name="modeshaper.state_reader">
          <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
          <topic>
            <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
            <resourceLimitsQos><max_samples>200000</max_samples><max_instances>200000</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos>
          </topic>
        </data_reader>
        <data_writer profile_name="modeshaper.server_info_writer">
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>TRANSIENT_LOCAL</kind></durability>
            <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>3</sec></lease_duration><announcement_period><sec>1</sec></announcement_period></liveliness>
          </qos>
          <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
        </data_writer>
        <data_reader profile_name="modeshaper.server_info_reader">
          <qos>
            <reliability><kind>RELIABLE</kind></reliability>
            <durability><kind>TRANSIENT_LOCAL</kind></durability>
            <liveliness><kind>AUTOMATIC</kind><lease_duration><sec>3</sec></lease_duration></liveliness>
          </qos>
          <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
        </data_reader>
        <data_writer profile_name="modeshaper.plant_state_writer">
          <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability><publishMode><kind>SYNCHRONOUS</kind></publishMode></qos>
          <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
        </data_writer>
        <data_reader profile_name="modeshaper.plant_state_reader">
          <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
          <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos></topic>
        </data_reader>
        <data_writer profile_name="modeshaper.plant_command_writer">
          <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability><publishMode><kind>SYNCHRONOUS</kind></publishMode></qos>
          <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
        </data_writer>
        <data_reader profile_name="modeshaper.plant_command_reader">
          <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
          <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
        </data_reader>
      </profiles>
    </dds>
  modeshaperd.toml: |
    workers = 2
    queue_capacity = 4096
    max_job_seconds = 3600
    progress_hz = 4
    log_format = "json"
    log = "info"
    shutdown_grace_s = 10
    # Finished jobs the store keeps (about 2 KB each): 400 000 fit the 1Gi volume claimed
    # below; raise both together.
    store_retention_jobs = 400000
---
apiVersion: v1
kind: Service
metadata:
  name: modeshaperd
  labels:
    app.kubernetes.io/name: modeshaperd
    app.kubernetes.io/part-of: modeshaper
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: modeshaperd
  ports:
    - name: metrics
      port: 9464
      targetPort: 9464
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: modeshaperd
  labels:
    app.kubernetes.io/name: modeshaperd
    app.kubernetes.io/part-of: modeshaper
spec:
  serviceName: modeshaperd
  replicas: 2
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: modeshaperd
  template:
    metadata:
      labels:
        app.kubernetes.io/name: modeshaperd
        app.kubernetes.io/part-of: modeshaper
    spec:
      # DDS discovery between nodes (see README.md); with host networking two replicas on one
      # node would share the metrics port, hence the anti-affinity.
      hostNetwork: true
      dnsPolicy: ClusterFirstWithHostNet
      affinity:
        podAntiAffinity:
          requiredDuringSchedulingIgnoredDuringExecution:
            - labelSelector:
                matchLabels:
                  app.kubernetes.io/name: modeshaperd
              topologyKey: kubernetes.io/hostname
      # SIGTERM drains: admission stops, running jobs get shutdown_grace_s, the rest stay
      # queued in the store for the next start.
      terminationGracePeriodSeconds: 40
      securityContext:
        runAsUser: 10001
        runAsGroup: 10001
        runAsNonRoot: true
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: modeshaperd
          image: localhost/modeshaper:latest
          imagePullPolicy: IfNotPresent
          command: ["/usr/local/bin/modeshaperd"]
          args: ["--config", "/etc/modeshaper/modeshaperd.toml", "--store", "/var/lib/modeshaper/store.db"]
          env:
            - name: MODESHAPERD_SERVER_ID
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: MODESHAPER_DDS_DOMAIN
              value: "0"
            - name: MODESHAPER_DDS_PROFILES
              value: /etc/modeshaper/fastdds/modeshaper.xml
            - name: MODESHAPERD_HTTP
              value: 127.0.0.1:9464
            # glibc per-thread free-block cache: 8-13 % less CPU per Ipopt trial (docs/benchmarks.md)
            - name: GLIBC_TUNABLES
              value: glibc.malloc.tcache_count=64
          ports:
            - name: metrics
              containerPort: 9464
          # /healthz answers 200 while serving, 503 while draining.
          startupProbe:
            httpGet:
              host: 127.0.0.1
              path: /healthz
              port: 9464
            periodSeconds: 2
            failureThreshold: 30
          livenessProbe:
            httpGet:
              host: 127.0.0.1
              path: /healthz
              port: 9464
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          readinessProbe:
            httpGet:
              host: 127.0.0.1
              path: /healthz
              port: 9464
            periodSeconds: 5
            timeoutSeconds: 2
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              memory: 4Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: store
              mountPath: /var/lib/modeshaper
            - name: config
              mountPath: /etc/modeshaper/modeshaperd.toml
              subPath: modeshaperd.toml
              readOnly: true
            - name: config
              mountPath: /etc/modeshaper/fastdds/modeshaper.xml
              subPath: modeshaper.xml
              readOnly: true
            - name: tmp
              mountPath: /tmp
            - name: shm
              mountPath: /dev/shm
      volumes:
        - name: config
          configMap:
            name: modeshaper-fastdds
        - name: tmp
          emptyDir: {}
        - name: shm
          emptyDir:
            medium: Memory
            sizeLimit: 64Mi
  volumeClaimTemplates:
    - metadata:
        name: store
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 1Gi
