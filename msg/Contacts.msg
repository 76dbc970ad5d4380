# All contacts of one simulation step. Topic /hand/contacts, at the joint-state rate,
# also when empty (no contact is information too).

# stamp: simulation time of the step; frame_id: "world".
std_msgs/Header header

Contact[] contacts
