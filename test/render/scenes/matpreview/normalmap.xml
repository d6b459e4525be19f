<!-- matpreview's preview object: rough aluminium under the tiles' normal map. -->
<bsdf type="normalmap">
    <texture type="bitmap" name="normalmap">
        <string name="filename" value="../../common/textures/floor_tiles_normalmap.jpg"/>
        <boolean name="raw" value="true"/>
    </texture>
    <bsdf type="roughconductor">
        <string name="material" value="Al"/>
        <float name="alpha" value="0.2"/>
    </bsdf>
</bsdf>
