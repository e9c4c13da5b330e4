-- Experiments: what each episode did to its object and how many grasps it took.
-- The experiment's grasp mode, force sensing, controller version and harm settings are
-- in its `config` JSON; these columns are per episode so that they can be filtered.
ALTER TABLE experiment_episodes ADD COLUMN crushed INTEGER;          -- 1: the object broke
ALTER TABLE experiment_episodes ADD COLUMN deformation_mm REAL;      -- deepest permanent dent
ALTER TABLE experiment_episodes ADD COLUMN grasp_attempts INTEGER;   -- grasps the controller made
ALTER TABLE experiment_episodes ADD COLUMN crush_force_n REAL;       -- drawn for this episode
ALTER TABLE experiment_episodes ADD COLUMN yield_force_n REAL;
CREATE INDEX experiment_episodes_crushed ON experiment_episodes (experiment_id, crushed);
