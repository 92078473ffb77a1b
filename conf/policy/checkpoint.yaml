# A trained agent: policy.path=<checkpoint file or training run dir> (policy.greedy=true takes
# the argmax; policy.temperature=T samples from softmax(logits / T); policy.search_weight=β
# adds β × the horizon planner's score of each move (policy.horizon moves ahead) to the logits;
# policy.transfer=true evaluates on another map prior or sensor).
name: checkpoint
path: ???
