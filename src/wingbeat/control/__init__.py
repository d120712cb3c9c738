"""Controllers: the protocol a controller speaks, the paper's controller, the other designs and their registry."""
