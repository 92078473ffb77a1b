# A trained agent: policy.path=<checkpoint file or training run dir> (policy.greedy=true takes
# the argmax; policy.temperature=T samples from softmax(logits / T); policy.transfer=true
# evaluates on another map prior or sensor).
name: checkpoint
path: ???
