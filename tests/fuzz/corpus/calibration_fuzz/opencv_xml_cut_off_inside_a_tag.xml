<?xml version="1.0"?>
<opencv_storage>
<K1 type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt><data>360 0 120 0 360 90 0 0 1</data></K1>
<D1 type_id="opencv-matrix"><rows>1</rows><cols>4</cols><dt>d</dt><data>0 ÿÿÿÿ0</data></D1>
<K2 type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt><data>360 0 120 0 360 90 0 0 1</data></K2>
<D2 type_id=