# firmware_iface tests arrive with the DroneCAN stack and tape-fc (issues 6 and 7).
