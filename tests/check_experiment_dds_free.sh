#!/bin/sh
# Fails if anything under experiment/ includes a Fast DDS / Fast CDR header, a header generated
# from idl/ (<Name>.h, <Name>PubSubTypes.h) or a common/dds header: the study logic is DDS-free.
root=${1:?source dir}
idl_names=$(ls "$root/idl" | sed -n 's/\.idl$//p' | paste -sd'|' -)
pattern="#include *[<\"]((fastdds|fastrtps|fastcdr)/|dds/|($idl_names)(PubSubTypes)?\\.h[>\"])"
if grep -rnE "$pattern" "$root/experiment"; then
  echo "experiment/ must not include DDS or generated headers (see services/recording)" >&2
  exit 1
fi
echo "experiment/ is DDS-free"
