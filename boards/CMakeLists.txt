# Per-board configs, systemd units, udev rules and gadget scripts are data;
# install rules arrive with the packaging work.
