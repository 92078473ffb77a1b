# A trained agent: policy.path=<checkpoint file or training run dir>.
name: checkpoint
path: ???
greedy: false  # the paper samples from pi; true takes the argmax
transfer: false  # true: evaluate on another map prior or sensor than trained on
