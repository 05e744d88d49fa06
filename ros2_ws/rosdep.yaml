# rosdep keys that the packages' package.xml use and ros/rosdistro does not define
# (python3-rosbags-pip and the python3-* apt keys it does define).  On the rig PC:
#   echo "yaml file://$PWD/rosdep.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-hgb.list
#   rosdep update
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-nidaqmx-pip:
  debian:
    pip:
      packages: [nidaqmx]
  ubuntu:
    pip:
      packages: [nidaqmx]
python3-distributed-pip:
  debian:
    pip:
      packages: [distributed]
  ubuntu:
    pip:
      packages: [distributed]
python3-pyarrow-pip:
  debian:
    pip:
      packages: [pyarrow]
  ubuntu:
    pip:
      packages: [pyarrow]
python3-emcee-pip:
  debian:
    pip:
      packages: [emcee]
  ubuntu:
    pip:
      packages: [emcee]
python3-arviz-pip:
  debian:
    pip:
      packages: [arviz]
  ubuntu:
    pip:
      packages: [arviz]
python3-threadpoolctl-pip:
  debian:
    pip:
      packages: [threadpoolctl]
  ubuntu:
    pip:
      packages: [threadpoolctl]
