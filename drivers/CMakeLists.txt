# emask_drivers: one interface per device class with real and simulated
# backends chosen at run time from board-config URLs. Arrives with the
# drivers work; nothing is built here yet.
