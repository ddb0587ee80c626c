"""PPO for Bob, in the shape of rsl_rl (algorithm, modules, storage, runner).

Why our own and not `rsl-rl-lib`: its runner saves and loads checkpoints with
torch.save/torch.load (pickle), which this project never loads; its 5.x
interface wants TensorDict observation groups and brings onnx, onnxscript and
GitPython; and on two CPU cores the per-iteration overheads matter, so the loop
here is numpy in, torch only for the networks, with nothing between.
"""
