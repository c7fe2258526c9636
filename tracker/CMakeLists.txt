# emask_tracker: the on-device spot tracker (see issue 3). Pure compute.
