<scene version="2.1.0">
	<bsdf type="itu-radio-material" id="marble">
		<string name="type" value="marble"/>
		<float name="thickness" value="0.1"/>
	</bsdf>
	<bsdf type="itu-radio-material" id="metal">
		<string name="type" value="metal"/>
		<float name="thickness" value="0.2"/>
	</bsdf>
	<bsdf type="diffuse" id="itu_concrete"/>
	<shape type="ply" id="box-ply">
		<string name="filename" value="meshes/box.ply"/>
		<ref id="marble" name="bsdf"/>
	</shape>
	<shape type="obj" id="box-obj">
		<string name="filename" value="meshes/box.obj"/>
		<bsdf type="itu-radio-material"><string name="type" value="concrete"/></bsdf>
		<transform name="to_world">
			<translate x="30" y="0" z="0"/>
			<rotate x="1" angle="90"/>
			<scale value="2"/>
			<matrix value="1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"/>
		</transform>
	</shape>
	<shape type="ply" id="box-moved">
		<string name="filename" value="meshes/box.ply"/>
		<ref id="metal"/>
		<transform name="to_world"><translate value="-40 5 0"/><rotate z="1" angle="30"/></transform>
	</shape>
	<shape type="rectangle" id="skipped"/>
</scene>
