# emaskd, the appliance daemon. Arrives with the firmware work; nothing is
# built here yet.
