# hal tests arrive with the CAN bus (issue 6).
