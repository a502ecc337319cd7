# The simulator's ground truth (with scene.perception_noise_m / source.perception_noise_m added by the
# simulated cell): the reference that perception=rgbd is measured against.
name: truth
# more objects than this is an error (null: any number)
max_objects: null
