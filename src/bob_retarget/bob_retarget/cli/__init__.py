"""./bob retarget, ./bob clips, ./bob bench retarget and the BVH/DeepMimic comparison."""
