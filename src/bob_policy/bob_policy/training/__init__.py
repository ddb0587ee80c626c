"""Training: ./bob train, distillation, handover states, the training benchmark."""
