-- What the engine printed when the target was last built (or what an imported archive recorded).
SELECT info_json FROM targets WHERE hash = ?1;
