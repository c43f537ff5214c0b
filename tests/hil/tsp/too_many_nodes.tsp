NAME : too_many_nodes
TYPE : TSP
COMMENT : only the header: the DIMENSION line is refused
DIMENSION : 300
EDGE_WEIGHT_TYPE : EUC_2D
NODE_COORD_SECTION
1 0 0
EOF
