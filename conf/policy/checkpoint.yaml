# A trained agent: policy.path=<checkpoint file or training run dir> (policy.greedy=true takes
# the argmax; policy.temperature=T samples from softmax(logits / T); policy.search_weight=β
# adds β × the horizon planner's score of each move (policy.horizon moves ahead) to the logits;
# policy.search_weight_final=β' moves β on a line to β' at the episode's last step,
# policy.pull=richest aims the planner's terminal pull at the richest unread window and
# policy.truncate=true plans only the moves left in the last steps (the beyond table's first
# row); policy.transfer=true evaluates on another map prior or sensor).
name: checkpoint
path: ???
