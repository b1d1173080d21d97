kinfuse_manifest: 1
library: libexample.so
sdk_version: "0.1.0"
abi: "gcc12-libstdc++-eigen3.4"
plugins:
  - {name: example_filter, kind: filter, version: "1.0.0", description: "an example"}
  - name: example_driver
    kind: sensor_driver
    version: "1.0.0"
